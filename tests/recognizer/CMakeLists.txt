dteach_add_test(recognizer recognizer DEPS dteach::recognizer)
dteach_add_test(recognizer params DEPS dteach::recognizer)
dteach_add_test(recognizer property DEPS dteach::recognizer)
dteach_add_test(recognizer report DEPS dteach::recognizer nlohmann_json::nlohmann_json)
