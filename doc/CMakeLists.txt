# The user guide (Sphinx) and the tutorials (Jupyter notebooks, run as tests).

# Sets <missing> to TRUE (and says what to install) if Debian's interpreter
# cannot import one of the Python modules the docs or tutorials need.
function(cellflow_check_python_modules missing modules what packages)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import ${modules}"
                  RESULT_VARIABLE failed OUTPUT_QUIET ERROR_QUIET)
  if(failed)
    message(STATUS "${what}: ${Python_EXECUTABLE} cannot import ${modules} "
                   "(Debian: apt-get install ${packages})")
  endif()
  set(${missing} ${failed} PARENT_SCOPE)
endfunction()

add_subdirectory(tutorials)

# `cmake --build build --target doc` builds the user guide into build/doc/html.
# Sphinx imports the built package (autodoc), so the package is built first.
# Warnings are errors (-W, --keep-going lists all of them), and every build
# starts from a fresh environment (-E): an incremental build would not repeat
# the warnings of unchanged pages.
set(CELLFLOW_DOC_HTML ${CMAKE_CURRENT_BINARY_DIR}/html)
cellflow_check_python_modules(CELLFLOW_SPHINX_MISSING "sphinx, myst_parser, sphinx_rtd_theme"
  "The target 'doc' and the test doc_html will fail"
  "python3-sphinx python3-myst-parser python3-sphinx-rtd-theme")
# The build, as a command line for a doctree and an output folder.
set(CELLFLOW_SPHINX ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python OMP_NUM_THREADS=1
    ${Python_EXECUTABLE} -m sphinx -b html -W --keep-going -E -q)
add_custom_target(doc
  COMMAND ${CELLFLOW_SPHINX} -d ${CMAKE_CURRENT_BINARY_DIR}/doctrees
          ${CMAKE_CURRENT_SOURCE_DIR}/sphinx ${CELLFLOW_DOC_HTML}
  COMMENT "Building the user guide in ${CELLFLOW_DOC_HTML}"
  VERBATIM)
add_dependencies(doc cellflow_python)

# CI catches broken docs: the same build as a test, into its own folder, so
# that it never races with `cmake --install` (test install_prefix) copying
# build/doc/html.
add_test(NAME doc_html
         COMMAND ${CELLFLOW_SPHINX} -d ${CMAKE_CURRENT_BINARY_DIR}/test/doctrees
                 ${CMAKE_CURRENT_SOURCE_DIR}/sphinx ${CMAKE_CURRENT_BINARY_DIR}/test/html)
set_tests_properties(doc_html PROPERTIES LABELS doc TIMEOUT 120)
if(CELLFLOW_SPHINX_MISSING)
  set_tests_properties(doc_html PROPERTIES DISABLED TRUE)
endif()
