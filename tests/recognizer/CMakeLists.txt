dteach_add_test(recognizer recognizer DEPS dteach::recognizer)
dteach_add_test(recognizer params DEPS dteach::recognizer)
dteach_add_test(recognizer property DEPS dteach::recognizer)
