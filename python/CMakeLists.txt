# The pure-Python part of the package is copied next to the extension in
# build/python/cellflow at every build, so `PYTHONPATH=build/python` works.
file(GLOB_RECURSE CELLFLOW_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cellflow/*.py)
set(CELLFLOW_PY_STAMPS)
foreach(src ${CELLFLOW_PY_SOURCES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  set(dst ${CMAKE_BINARY_DIR}/python/${rel})
  add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${dst}
                     DEPENDS ${src} COMMENT "Copying ${rel}" VERBATIM)
  list(APPEND CELLFLOW_PY_STAMPS ${dst})
endforeach()
add_custom_target(cellflow_python ALL DEPENDS ${CELLFLOW_PY_STAMPS})
add_dependencies(cellflow_python _cellflow)
