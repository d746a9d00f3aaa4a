recognizer: 5
