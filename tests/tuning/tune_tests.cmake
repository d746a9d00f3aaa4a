# Recognizer tuning tests.
