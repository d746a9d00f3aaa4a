// Placeholder until the closed-loop behaviour session lands.
namespace dteach::sim {}
