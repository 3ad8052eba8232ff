// An example robot program (C++): the paper's ride-share case, with libprivauction-client.
//
// Each robot computes its valuation row from its own position and the rides' pick-up points,
// submits it to its own privauctiond, and waits for its own ride. Every robot of the auction
// runs this with the same auction id, rides and value range.
//
//   robot --auction r7 --position 12.5,40 --rides 10,42:80,15:55,60
//         [--value-bits 12] [--max-distance 150] [--socket PATH] [--wait 300]
//
// Build: c++ -std=c++17 robot.cc $(pkg-config --cflags --libs privauction-client)
// Prints "ride 2 (55,60)" or "no ride" and exits 0; 3 if the auction aborted, 5 if it ran
// without this robot, 1 if the daemon cannot be reached or refuses, 2 for a bad command line.
#include <privauction/client.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace pc = privauction::client;

namespace {

bool ParsePoint(const std::string& text, pc::Point* p) {
  char* end = nullptr;
  p->x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != ',') return false;
  const char* y = end + 1;
  p->y = std::strtod(y, &end);
  return end != y && *end == '\0';
}

int Usage(const std::string& why) {
  std::cerr << "robot: " << why
            << "\nusage: robot --auction ID --position X,Y --rides X,Y:X,Y:... [--value-bits B]"
               " [--max-distance D] [--socket PATH] [--wait SECONDS]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> opt = {{"--value-bits", "12"},
                                            {"--max-distance", "150"},
                                            {"--socket", pc::DefaultSocket()},
                                            {"--wait", "300"}};
  for (int i = 1; i + 1 < argc; i += 2) opt[argv[i]] = argv[i + 1];
  if (argc % 2 == 0) return Usage("every option takes a value");
  pc::Point me;
  if (!opt.count("--auction") || !opt.count("--position") || !opt.count("--rides")) {
    return Usage("--auction, --position and --rides are required");
  }
  if (!ParsePoint(opt["--position"], &me)) return Usage("--position must be X,Y");
  std::vector<pc::Point> rides;
  std::vector<std::string> names;
  std::stringstream list(opt["--rides"]);
  for (std::string item; std::getline(list, item, ':');) {
    pc::Point p;
    if (!ParsePoint(item, &p)) return Usage("--rides must be X,Y:X,Y:...");
    names.push_back("ride-" + std::to_string(rides.size()));
    rides.push_back(p);
  }
  const int bits = std::atoi(opt["--value-bits"].c_str());
  try {
    const std::vector<int64_t> row =
        pc::RideShareRow(me, rides, bits, std::strtod(opt["--max-distance"].c_str(), nullptr));
    pc::Client client(opt["--socket"]);
    client.Submit(opt["--auction"], row, {names, bits});
    std::optional<pc::Result> result;
    client.Watch(
        opt["--auction"],
        [&](const pc::Event& e) {
          if (e.kind == "retried") {
            std::cerr << "attempt " << e.attempt << " lost a robot; running again\n";
          }
          if (e.result) result = e.result;
          return true;
        },
        std::chrono::seconds(std::atoi(opt["--wait"].c_str())));
    if (result->state == "assigned") {
      const pc::Point& p = rides.at(static_cast<size_t>(*result->task));
      std::printf("ride %d (%g,%g)\n", *result->task, p.x, p.y);
      return 0;
    }
    if (result->state == "unassigned") {
      std::printf("no ride\n");
      return 0;
    }
    std::cerr << "auction " << result->state << ": " << result->reason << "\n";
    return result->state == "missed" ? 5 : 3;
  } catch (const pc::Error& e) {
    std::cerr << "robot: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    return Usage(e.what());
  }
}
