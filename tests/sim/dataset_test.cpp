// Placeholder: tests land with their issue.
#include <gtest/gtest.h>
