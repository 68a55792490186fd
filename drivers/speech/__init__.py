"""Speech output: pyttsx3 with espeak-ng rendered to audio, played through sounddevice."""
