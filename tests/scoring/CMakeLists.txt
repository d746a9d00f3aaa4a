dteach_add_test(scoring scoring DEPS dteach::scoring nlohmann_json::nlohmann_json)
