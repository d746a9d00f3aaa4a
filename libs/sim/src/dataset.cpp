// Placeholder until randomized datasets land.
namespace dteach::sim {}
