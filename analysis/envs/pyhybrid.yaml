# Software of every rule for `snakemake --software-deployment-method conda` (optional; the
# default is the project's virtual environment, see the README).  It builds the package and
# its C core from this repository (GSL and a C compiler from conda-forge).
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - numpy>=1.24
  - scipy>=1.10
  - pandas>=2.0
  - h5py>=3.8
  - matplotlib>=3.7
  - cffi>=1.16
  - pyyaml>=6
  - tqdm>=4.60
  - gsl
  - pkg-config
  - c-compiler
  - pip
  - pip:
      - "-e ../.."
