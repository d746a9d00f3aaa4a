[recognizer, a]
