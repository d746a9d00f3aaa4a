recognizer:
  "\e[31m\r\0x": 1
