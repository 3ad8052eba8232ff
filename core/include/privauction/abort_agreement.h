// The agreed abort (engine.h, "Failure"), shared by the engine's parties and by committee
// clients (committee.h): a party that fails announces its view, collects the abort frames of the
// session for a grace period, and re-announces whenever it learns of an earlier one, so that the
// least (step, culprit, cause) floods to every party that can still hear the others.
#pragma once

#include <vector>

#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauction {

// The order in which competing aborts are resolved: the earliest step wins, then the culprit,
// the cause and the reporter (so that every party settles on the same one).
bool AbortBefore(const AbortInfo& a, const AbortInfo& b);

// Announces `mine` and returns the least abort heard until `grace` has passed, or sooner once an
// abort frame has come from every endpoint in `peers` (transport indices). A frame that does not
// decode counts as a DataLoss abort blamed on its sender at `mine.step`, reported by this party.
AbortInfo AgreeAbort(Transport& transport, const AbortInfo& mine, const std::vector<int>& peers,
                     Clock::duration grace);

}  // namespace privauction
