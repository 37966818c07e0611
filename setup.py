"""Packages: everything under spacerobot/, and generated/ installed as spacerobot.generated.

The metadata is in pyproject.toml; only the package list needs code, because
setuptools' find in pyproject.toml cannot rename a folder's packages.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["spacerobot", "spacerobot.*"])
    + ["spacerobot.generated"]
    + [f"spacerobot.generated.{p}" for p in find_packages("generated")]
)
