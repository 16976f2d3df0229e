"""Build hook: setuptools only needs to know about the cffi extension (see pyhybrid/_build.py)."""

from setuptools import setup

setup(cffi_modules=["pyhybrid/_build.py:ffibuilder"])
