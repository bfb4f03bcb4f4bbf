"""Shipped drive models: the thesis drive's TOML configuration and its MJCF files.

Installed as ``adcs_mj.models`` so that code finds them with
:mod:`importlib.resources` whether the package is installed editable or as a wheel.
"""
