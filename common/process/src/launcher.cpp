#include "coopnav/process/launcher.hpp"

#include "coopnav/process/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace coopnav::process {

namespace {

volatile std::sig_atomic_t g_interrupt = 0;
void on_interrupt(int) { g_interrupt = 1; }

struct Child {
  std::string name;
  int robot = -1;  // -1: fusion center
  pid_t pid = -1;
  bool running = true;
  ProcessOutcome outcome;
  std::chrono::steady_clock::time_point start;
  std::vector<std::string> args;  // to start it again
  std::filesystem::path log;
};

pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log, bool append = false) {
  std::filesystem::create_directories(log.parent_path());
  std::vector<std::string> a = args;
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC), 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

}  // namespace

bool LaunchResult::ok() const {
  if (interrupted || timed_out) return false;
  for (const auto& p : processes) {
    if (p.exit_code != 0 && !p.killed_by_plan) return false;
  }
  return true;
}

long StateLines::operator()(const std::filesystem::path& state_csv) {
  const int fd = ::open(state_csv.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0) {  // the size and inode of the file that is read, not of a path re-resolved
    if (fd >= 0) ::close(fd);
    seen_.erase(state_csv);
    return -1;
  }
  Seen& s = seen_[state_csv];
  if (s.inode != static_cast<std::uintmax_t>(st.st_ino) || static_cast<std::uintmax_t>(st.st_size) < s.offset) {
    s = Seen{static_cast<std::uintmax_t>(st.st_ino), 0, 0};
  }
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::pread(fd, buf, sizeof buf, static_cast<off_t>(s.offset));
    if (n <= 0) break;
    s.newlines += std::count(buf, buf + n, '\n');  // a line without its newline is not complete yet
    s.offset += static_cast<std::uintmax_t>(n);
    bytes_read_ += static_cast<std::uintmax_t>(n);
  }
  ::close(fd);
  return s.newlines - 1;  // the header
}

std::filesystem::path executable_dir() {
  return std::filesystem::canonical("/proc/self/exe").parent_path();
}

namespace {

class Control final : public TeamControl {
public:
  Control(const LaunchSpec& spec, std::vector<Child>& children, std::chrono::steady_clock::time_point t0,
          StateLines& state_lines)
      : spec_(spec), children_(children), t0_(t0), state_lines_(state_lines) {}
  double elapsed_s() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  long lowest_step() const override {
    long lowest = -2;
    for (const auto& c : children_) {
      if (c.robot < 0 || !c.running) continue;
      const long n = state_lines_(spec_.out_dir / c.name / "state.csv") - 1;
      lowest = lowest == -2 ? n : std::min(lowest, n);
    }
    return lowest == -2 ? -1 : std::max(-1L, lowest);
  }
  long steps_of(int id) const override {
    return state_lines_(spec_.out_dir / ("agent_" + std::to_string(id)) / "state.csv") - 1;
  }
  bool running(int id) const override {
    const Child* c = find(id);
    return c && c->running;
  }
  bool kill(int id) override {
    Child* c = find(id);
    if (!c || !c->running) return false;
    ::kill(c->pid, SIGKILL);
    c->outcome.killed_by_plan = true;
    return true;
  }
  bool restart(int id, const std::vector<std::string>& extra_args) override {
    Child* old = find(id);
    if (!old || old->running) return false;
    Child c = *old;
    c.args.insert(c.args.end(), extra_args.begin(), extra_args.end());
    c.outcome = ProcessOutcome{};
    c.outcome.robot = old->outcome.robot;
    c.outcome.incarnation = old->outcome.incarnation + 1;
    c.name = old->name;
    c.running = true;
    c.pid = spawn(c.args, c.log, /*append=*/true);
    c.start = std::chrono::steady_clock::now();
    children_.push_back(c);
    return true;
  }

private:
  Child* find(int id) {  // the latest incarnation
    for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
      if ((id == 0 && it->robot < 0) || (id > 0 && it->robot == id)) return &*it;
    }
    return nullptr;
  }
  const Child* find(int id) const { return const_cast<Control*>(this)->find(id); }

  const LaunchSpec& spec_;
  std::vector<Child>& children_;
  std::chrono::steady_clock::time_point t0_;
  StateLines& state_lines_;
};

}  // namespace

LaunchResult launch_team(const LaunchSpec& spec, long total_steps, const ProgressCallback& progress) {
  LaunchResult result;
  std::vector<Child> children;
  children.reserve(spec.robots.size() + 16);
  const auto t0 = std::chrono::steady_clock::now();
  result.team = spec.team.empty() ? new_team_name() : spec.team;
  auto common_args = [&](std::vector<std::string>& a) {
    if (spec.source_args.empty()) {
      a.insert(a.end(), {"--scenario", spec.scenario.string(), "--run", std::to_string(spec.run)});
    } else {
      a.insert(a.end(), spec.source_args.begin(), spec.source_args.end());
    }
    a.insert(a.end(), {"--out", spec.out_dir.string(), "--domain", std::to_string(spec.domain), "--team",
                       result.team, "--log-level", spec.log_level});
    if (!spec.qos.empty()) a.insert(a.end(), {"--qos", spec.qos});
  };
  g_interrupt = 0;
  auto old_int = std::signal(SIGINT, on_interrupt);
  auto old_term = std::signal(SIGTERM, on_interrupt);
  if (spec.fusion_center) {
    std::vector<std::string> a = spec.center_prefix;
    a.push_back((spec.bin_dir / "coopnav-fusion-center").string());
    common_args(a);
    if (!spec.algorithm.empty()) a.insert(a.end(), {"--algorithm", spec.algorithm});
    a.insert(a.end(), spec.center_args.begin(), spec.center_args.end());
    Child c;
    c.name = "fusion_center";
    c.args = a;
    c.log = spec.out_dir / "fusion_center" / "stderr.log";
    c.pid = spawn(a, c.log);
    c.start = std::chrono::steady_clock::now();
    children.push_back(c);
  }
  for (int id : spec.robots) {
    std::vector<std::string> a;
    if (auto it = spec.prefix.find(id); it != spec.prefix.end()) a = it->second;
    a.push_back((spec.bin_dir / "coopnav-agent").string());
    common_args(a);
    a.insert(a.end(), {"--id", std::to_string(id)});
    if (!spec.algorithm.empty()) a.insert(a.end(), {"--algorithm", spec.algorithm});
    if (spec.pace > 0) a.insert(a.end(), {"--pace", std::to_string(spec.pace)});
    a.insert(a.end(), spec.extra_agent_args.begin(), spec.extra_agent_args.end());
    if (auto it = spec.agent_args.find(id); it != spec.agent_args.end()) a.insert(a.end(), it->second.begin(), it->second.end());
    Child c;
    c.name = "agent_" + std::to_string(id);
    c.robot = id;
    c.outcome.robot = id;
    c.args = a;
    c.log = spec.out_dir / c.name / "stderr.log";
    c.pid = spawn(a, c.log);
    c.start = std::chrono::steady_clock::now();
    children.push_back(c);
  }
  StateLines state_lines;
  Control control(spec, children, t0, state_lines);

  bool killed_planned = false;
  auto last_progress = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (true) {
    bool any = false;
    for (auto& c : children) {
      if (!c.running) continue;
      int status = 0;
      const pid_t r = waitpid(c.pid, &status, WNOHANG);
      if (r == c.pid) {
        c.running = false;
        c.outcome.name = c.name;
        c.outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
        c.outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.start).count();
      } else {
        any = true;
      }
    }
    if (spec.on_tick && !result.interrupted && !result.timed_out) {
      spec.on_tick(control);
      for (const auto& c : children) any = any || c.running;  // a restart
    }
    if (!any) break;
    if (g_interrupt && !result.interrupted) {
      result.interrupted = true;
      for (auto& c : children) {
        if (c.running) ::kill(c.pid, SIGINT);
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - t0 > spec.timeout && !result.timed_out) {
      result.timed_out = true;
      for (auto& c : children) {
        if (c.running) ::kill(c.pid, SIGKILL);
      }
    }
    if (now - last_progress > std::chrono::milliseconds(250)) {
      last_progress = now;
      long lowest = total_steps;
      for (const auto& c : children) {
        if (c.robot < 0 || !c.running) continue;
        const long n = state_lines(spec.out_dir / c.name / "state.csv");
        lowest = std::min(lowest, std::max(0L, n - 1));
        if (!killed_planned && n - 1 >= spec.kill_at_step &&
            ((spec.kill_robot && *spec.kill_robot == c.robot) || spec.kill_center)) {
          for (auto& victim : children) {
            const bool hit = spec.kill_center ? victim.robot < 0 : victim.robot == *spec.kill_robot;
            if (hit && victim.running) {
              ::kill(victim.pid, SIGKILL);
              victim.outcome.killed_by_plan = true;
            }
          }
          killed_planned = true;
        }
      }
      if (progress) progress(lowest, total_steps);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  for (auto& c : children) {
    c.outcome.name = c.name + (c.outcome.incarnation > 0 ? "#" + std::to_string(c.outcome.incarnation) : "");
    result.processes.push_back(c.outcome);
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace coopnav::process
