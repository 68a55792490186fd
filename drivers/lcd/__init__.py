"""Character LCD (HD44780 behind a PCF8574 I2C backpack) for a sighted helper or clinician."""
