#include "privauctiond/start_rules.h"

namespace privauctiond {

std::string StartRefusal(const StartMessage& start, const StartView& here, bool robot,
                         bool stopping, const std::string& link_down, int ceiling) {
  if (stopping) return "this daemon is stopping";
  if (!link_down.empty()) return "its link to " + link_down + " is down";
  if (!robot) {
    if (here.live || here.ended) return "it has already started or ended here";
    if (start.value_bits > ceiling) {
      return "value_bits " + std::to_string(start.value_bits) + " is above this fleet's " +
             std::to_string(ceiling);
    }
    return "";
  }
  if (here.ended && !here.live) return "it has already ended here (e.g. its submit timeout passed)";
  if (!here.live) return "no submission (withdrawn)";
  if (!here.waiting) return "it has already started here";
  if (here.tasks != start.tasks || here.task_hash != start.task_hash) return "another task list";
  if (here.value_bits != start.value_bits) {
    return "another value range (value_bits " + ValueBitsText(start.value_bits) + ", here " +
           ValueBitsText(here.value_bits) + ")";
  }
  return "";
}

}  // namespace privauctiond
