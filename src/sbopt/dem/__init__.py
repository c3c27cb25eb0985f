"""DEM biaxial tests: run them in LAMMPS (``sbopt simulate``) and compare them with the theory (``sbopt compare``)."""
