// Placeholder until recognizer tuning lands.
namespace dteach::tuning {}
