# Tutorials: each notebook is executed as a test (shortened, see the notebooks).
#
#   ctest -L tutorials          (or: ctest -R tutorial --output-on-failure)
#
# Each test runs `python -m nbconvert --execute` on the notebook with
# CELLFLOW_TUTORIAL_QUICK=1 (short runs, about a minute each on one thread);
# the executed notebook, with its outputs and figures, is written to this
# build folder, and the files the notebook writes (VTK, data, PNG) to
# <build>/doc/tutorials/<name>_output. The notebooks in the source tree are
# stored without outputs.
#
# The kernel is ${Python_EXECUTABLE} (Debian's interpreter, which has numpy and
# matplotlib): a kernelspec "python3" is written below and found first through
# JUPYTER_PATH. Jupyter's and IPython's configuration, runtime files and
# matplotlib's configuration also go to this build folder, so that kernels,
# profiles or startup scripts in the user's home do not change the run.
# Needs python3-nbconvert, python3-nbclient, python3-ipykernel, python3-matplotlib.

set(CELLFLOW_TUTORIALS friction_calibration rbc_shear)
set(CELLFLOW_JUPYTER_DIR ${CMAKE_CURRENT_BINARY_DIR}/jupyter)

file(WRITE ${CELLFLOW_JUPYTER_DIR}/kernels/python3/kernel.json
"{
 \"argv\": [\"${Python_EXECUTABLE}\", \"-m\", \"ipykernel_launcher\", \"-f\", \"{connection_file}\"],
 \"display_name\": \"Python 3 (CellFlow tutorials)\",
 \"language\": \"python\"
}
")

cellflow_check_python_modules(CELLFLOW_TUTORIALS_MISSING "nbconvert, nbclient, ipykernel, matplotlib"
  "Tutorial tests disabled"
  "python3-nbconvert python3-nbclient python3-ipykernel python3-matplotlib")

foreach(name ${CELLFLOW_TUTORIALS})
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${name}_output)
  file(MAKE_DIRECTORY ${output})
  add_test(NAME tutorial_${name}
           COMMAND ${Python_EXECUTABLE} -m nbconvert --to notebook --execute
                   --ExecutePreprocessor.timeout=600 --ExecutePreprocessor.kernel_name=python3
                   --output-dir ${CMAKE_CURRENT_BINARY_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/${name}.ipynb
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(tutorial_${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=1;CELLFLOW_TUTORIAL_QUICK=1;CELLFLOW_SOURCE_DIR=${CMAKE_SOURCE_DIR};CELLFLOW_TUTORIAL_OUTPUT=${output};JUPYTER_PATH=${CELLFLOW_JUPYTER_DIR};JUPYTER_CONFIG_DIR=${CELLFLOW_JUPYTER_DIR}/config;JUPYTER_RUNTIME_DIR=${CELLFLOW_JUPYTER_DIR}/runtime;IPYTHONDIR=${CELLFLOW_JUPYTER_DIR}/ipython;MPLCONFIGDIR=${CELLFLOW_JUPYTER_DIR}/matplotlib"
    LABELS tutorials
    TIMEOUT 900)
  if(CELLFLOW_TUTORIALS_MISSING)
    set_tests_properties(tutorial_${name} PROPERTIES DISABLED TRUE)
  endif()
endforeach()
