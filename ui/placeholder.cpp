// Removed once ui/ has real sources.
namespace pd::ui { int placeholder = 0; }
