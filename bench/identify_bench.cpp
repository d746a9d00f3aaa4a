// Placeholder: benchmarks land with their issue.
#include <benchmark/benchmark.h>
