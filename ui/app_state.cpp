#include "ui/app_state.h"

#include "core/util/error_text.h"

namespace pd::ui {

void report_error(AppState& s, const std::string& action, const std::string& what) {
  s.modal_title = action + " failed";
  s.modal_message = without_backtrace(what);  // a raw libtorch error carries its C++ frames
  log_error(action, ": ", s.modal_message);
}

}  // namespace pd::ui
