#include "ui/app_state.h"

namespace pd::ui {

void report_error(AppState& s, const std::string& action, const std::string& what) {
  s.modal_title = action + " failed";
  s.modal_message = what;
  log_error(action, ": ", what);
}

}  // namespace pd::ui
