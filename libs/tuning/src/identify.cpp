// Placeholder until identification lands.
namespace dteach::tuning {}
