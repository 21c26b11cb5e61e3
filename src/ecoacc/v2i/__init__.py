"""Vehicle-to-infrastructure messages at the boundary: SAE J2735 SPaT and its logs."""
