dteach_add_library(core SOURCES src/error.cpp src/atomic_file.cpp src/text_file.cpp src/yaml.cpp
  src/random.cpp src/sha256.cpp src/validate.cpp
  src/interrupt.cpp src/worker_pool.cpp PUBLIC_DEPS Eigen3::Eigen yaml-cpp)
