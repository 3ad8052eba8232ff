#include "diagnose.h"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>

namespace privauctiond::ctl {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kPrefix = "privauctionctl status: ";
constexpr size_t kMaxCheckOutput = 64 << 10;
constexpr int kExitCannotRun = 127;  // the child's, when exec fails (as a shell's)

std::string UserName(uid_t uid) {
  if (const passwd* pw = getpwuid(uid)) return pw->pw_name;
  return "uid " + std::to_string(uid);
}

std::string GroupName(gid_t gid) {
  if (const group* gr = getgrgid(gid)) return gr->gr_name;
  return "gid " + std::to_string(gid);
}

bool ListedIn(gid_t gid, const std::string& user) {
  const group* gr = getgrgid(gid);
  for (char** m = gr ? gr->gr_mem : nullptr; m != nullptr && *m != nullptr; ++m) {
    if (user == *m) return true;
  }
  return false;
}

// The caller may not connect: advice on the socket's group, or nothing.
std::optional<std::vector<std::string>> SocketPermission(const std::string& socket) {
  if (access(socket.c_str(), W_OK) == 0 || errno != EACCES) return std::nullopt;
  const std::string user = UserName(getuid());
  struct stat st {};
  if (stat(socket.c_str(), &st) != 0) {
    return std::vector<std::string>{kPrefix + std::string("user ") + user + " may not reach " +
                                    socket + " (its directory is closed to this user)"};
  }
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(st.st_mode & 07777));
  const std::string group = GroupName(st.st_gid);
  std::string line = kPrefix + std::string("user ") + user + " may not connect to " + socket +
                     " (owner " + UserName(st.st_uid) + ", group " + group + ", mode " + mode +
                     "): ";
  if (ListedIn(st.st_gid, user)) {
    line += user + " is in group " + group + " but this login is not yet: log in again";
  } else {
    line += "robot software must be in the socket's group " + group +
            (group == "privauction" ? "" : " (privauction under the package)") +
            ": sudo adduser " + user + " " + group + ", then log in again";
  }
  return std::vector<std::string>{line};
}

// A caller other than root that may not read the configuration cannot check it.
std::optional<std::string> ConfigUnreadable(const std::string& config) {
  if (geteuid() == 0 || access(config.c_str(), R_OK) == 0 || errno != EACCES) return std::nullopt;
  const bool packaged = config.rfind("/etc/privauctiond/", 0) == 0;
  return kPrefix + std::string("user ") + UserName(getuid()) + " may not read " + config +
         (packaged ? " (/etc/privauctiond is root:privauctiond, mode 0750: only root and the "
                     "daemon read it)" : "") +
         ", so the configuration and certificates cannot be checked from here: run the same "
         "command with sudo";
}

struct Identity {
  uid_t uid;
  gid_t gid;
  std::vector<gid_t> groups;
};

// The daemon user's ids and groups, looked up before fork (getpwnam is not fork-safe).
std::optional<Identity> LookUpUser(const std::string& user) {
  const passwd* pw = getpwnam(user.c_str());
  if (pw == nullptr) return std::nullopt;
  Identity id{pw->pw_uid, pw->pw_gid, std::vector<gid_t>(64)};
  int n = static_cast<int>(id.groups.size());
  if (getgrouplist(user.c_str(), pw->pw_gid, id.groups.data(), &n) < 0) {
    id.groups.resize(static_cast<size_t>(n));
    getgrouplist(user.c_str(), pw->pw_gid, id.groups.data(), &n);
  }
  id.groups.resize(static_cast<size_t>(std::max(n, 0)));
  return id;
}

struct CheckRun {
  std::string as;      // "" (the caller) or the user it ran as
  int exit_code = -1;  // -1: did not finish in time
  std::string output;  // stdout and stderr, as written
};

// In the child: become `as`, route output to `out`, run the check. Never returns.
[[noreturn]] void ExecCheck(const DiagnoseOptions& o, const std::string& config,
                            const std::optional<Identity>& as, int out) {
  dup2(out, STDOUT_FILENO);
  dup2(out, STDERR_FILENO);
  const int null = open("/dev/null", O_RDONLY);
  if (null >= 0) dup2(null, STDIN_FILENO);
  if (as && (setgroups(as->groups.size(), as->groups.data()) != 0 || setgid(as->gid) != 0 ||
             setuid(as->uid) != 0)) {
    std::fprintf(stderr, "cannot switch to user %s: %s\n", o.daemon_user.c_str(),
                 std::strerror(errno));
    _exit(kExitCannotRun);
  }
  const char* argv[] = {o.daemon.c_str(), "--check", "--config", config.c_str(), nullptr};
  execv(o.daemon.c_str(), const_cast<char* const*>(argv));
  std::fprintf(stderr, "cannot run %s: %s\n", o.daemon.c_str(), std::strerror(errno));
  _exit(kExitCannotRun);
}

// Reads the child's output until it closes or the deadline passes (false).
bool ReadUntilClosed(int fd, Clock::time_point deadline, std::string& out) {
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int n = poll(&p, 1, static_cast<int>(left.count()));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    char chunk[4096];
    const ssize_t got = read(fd, chunk, sizeof(chunk));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return true;
    if (out.size() < kMaxCheckOutput) out.append(chunk, static_cast<size_t>(got));
  }
}

CheckRun RunCheck(const DiagnoseOptions& o, const std::string& config) {
  CheckRun run;
  std::optional<Identity> as;
  if (geteuid() == 0 && !o.daemon_user.empty()) as = LookUpUser(o.daemon_user);
  if (as) run.as = o.daemon_user;
  int fds[2] = {-1, -1};
  const pid_t pid = pipe2(fds, O_CLOEXEC) == 0 ? fork() : -1;
  if (pid < 0) {
    run.exit_code = kExitCannotRun;
    run.output = "cannot start " + o.daemon + ": " + std::strerror(errno);
    for (const int fd : fds) {
      if (fd >= 0) close(fd);
    }
    return run;
  }
  if (pid == 0) ExecCheck(o, config, as, fds[1]);
  close(fds[1]);
  const bool closed = ReadUntilClosed(fds[0], Clock::now() + o.timeout, run.output);
  close(fds[0]);
  if (!closed) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (closed && WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  return run;
}

// The check's lines, indented, without the daemon's "privauctiond: " prefix.
void Quote(const std::string& output, std::vector<std::string>& lines) {
  size_t at = 0;
  while (at < output.size()) {
    size_t nl = output.find('\n', at);
    if (nl == std::string::npos) nl = output.size();
    std::string line = output.substr(at, nl - at);
    if (line.rfind("privauctiond: ", 0) == 0) line.erase(0, 14);
    if (!line.empty()) lines.push_back("  " + line);
    at = nl + 1;
  }
}

std::vector<std::string> CheckVerdict(const DiagnoseOptions& o, const std::string& config) {
  const CheckRun run = RunCheck(o, config);
  const std::string who = run.as.empty() ? "" : ", as user " + run.as + ",";
  const std::string command = o.daemon + " --check --config " + config;
  std::vector<std::string> lines;
  if (run.exit_code == 0 && o.connected) {
    lines.push_back(kPrefix + command + who + " finds the configuration, certificate and key "
                    "usable; the daemon may be starting, restarting or hung");
    return lines;
  }
  if (run.exit_code == 0) {
    lines.push_back(kPrefix + command + who + " finds the configuration, certificate and key "
                    "usable, so the daemon is just not running: sudo systemctl start privauctiond");
    return lines;
  }
  if (run.exit_code == kExitCannotRun) {
    Quote(run.output, lines);
    lines.insert(lines.begin(), kPrefix + std::string("cannot check the set-up "
                                                      "($PRIVAUCTIOND_DAEMON names another "
                                                      "privauctiond):"));
    return lines;
  }
  lines.push_back(kPrefix + command + who +
                  (run.exit_code < 0 ? " did not finish in time; it said:"
                                     : " exits " + std::to_string(run.exit_code) + ":"));
  Quote(run.output, lines);
  lines.push_back(kPrefix +
                  std::string("fix what it names, then: sudo systemctl restart privauctiond"));
  return lines;
}

std::string Absolute(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::absolute(path, ec);
  return ec ? path : p.string();
}

}  // namespace

std::string InstalledDaemon() {
  if (const char* env = std::getenv("PRIVAUCTIOND_DAEMON"); env != nullptr && *env != '\0') {
    return env;
  }
  return PRIVAUCTIOND_INSTALLED_DAEMON;
}

std::string DaemonUser() {
  if (const char* env = std::getenv("PRIVAUCTIOND_USER")) return env;
  return "privauctiond";
}

std::vector<std::string> DiagnoseUnreachable(const DiagnoseOptions& o) {
  if (auto denied = SocketPermission(o.socket)) return *denied;
  std::vector<std::string> lines;
  if (o.config.empty()) {
    lines.push_back(kPrefix + std::string("no configuration is known for ") + o.socket +
                    ": --config FILE checks that daemon's configuration and certificates");
  } else if (auto unreadable = ConfigUnreadable(o.config)) {
    lines.push_back(*unreadable);
  } else {
    lines = CheckVerdict(o, Absolute(o.config));
  }
  lines.push_back(kPrefix + std::string("the daemon's own account: systemctl status privauctiond; "
                                        "sudo journalctl -u privauctiond"));
  return lines;
}

}  // namespace privauctiond::ctl
