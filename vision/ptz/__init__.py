"""The paper's PTZ rapid-OCR pipeline: virtual scene, calibration, run time."""
