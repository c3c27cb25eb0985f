"""Shear-band detection from velocity fields (issue 7): see docs/detection.md."""
