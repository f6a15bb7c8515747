// Removed once render/ has real sources.
namespace pd::render { int placeholder = 0; }
