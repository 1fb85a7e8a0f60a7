# Tutorials: each notebook is executed as a test (shortened, see the notebooks).
