# The user guide (Sphinx) and the tutorials (Jupyter notebooks, run as tests).
add_subdirectory(tutorials)
