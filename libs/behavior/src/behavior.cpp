// Placeholder until the behaviour state machines land.
namespace dteach::behavior {}
