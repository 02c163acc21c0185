#include "arkiosk/hil_umockdev/testbed.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include <umockdev.h>

namespace arkiosk::hil {
namespace {

namespace fs = std::filesystem;

// The process's testbed and who uses it; `mutex` also serialises every call on it.
struct Shared {
  std::mutex mutex;
  UMockdevTestbed* testbed = nullptr;
  std::string root;
  int users = 0;
  std::set<std::string> attached;  // nodes served by a handler, whichever emulator's
};

Shared& shared() {
  static Shared s;
  return s;
}

// The /dev nodes ("/dev/hidraw0") of a device and its children: their uevents' DEVNAME.
std::vector<std::string> nodes_under(const fs::path& device_dir) {
  std::vector<std::string> nodes;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(device_dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->path().filename() != "uevent" || !it->is_regular_file(ec)) continue;
    std::ifstream uevent(it->path());
    std::string line;
    while (std::getline(uevent, line)) {
      if (line.rfind("DEVNAME=", 0) != 0) continue;
      const std::string name = line.substr(8);
      nodes.push_back(name.rfind("/dev/", 0) == 0 ? name : "/dev/" + name);
    }
  }
  return nodes;
}

// umockdev's remove_device leaves the bus and class links of a device's children behind:
// remove every link that now points nowhere.
void remove_dangling_links(const std::string& root) {
  std::error_code ec;
  for (const char* top : {"/sys/bus", "/sys/class", "/sys/dev"}) {
    for (auto it = fs::recursive_directory_iterator(root + top, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      if (it->is_symlink(ec) && !fs::exists(it->path(), ec)) fs::remove(it->path(), ec);
    }
  }
}

}  // namespace

SharedTestbed::SharedTestbed() {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  if (s.users++ == 0) {
    s.testbed = umockdev_testbed_new();  // sets $UMOCKDEV_DIR
    gchar* root = umockdev_testbed_get_root_dir(s.testbed);
    s.root = root;
    g_free(root);
  }
}

SharedTestbed::~SharedTestbed() {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  for (const std::string& node : attached_) {  // what the emulator did not detach itself
    umockdev_testbed_detach_ioctl(s.testbed, node.c_str(), nullptr);
    s.attached.erase(node);
  }
  if (--s.users == 0) {
    g_object_unref(s.testbed);  // removes the root and unsets $UMOCKDEV_DIR
    s.testbed = nullptr;
    s.root.clear();
  }
}

std::string SharedTestbed::root_dir() const {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  return s.root;
}

Status SharedTestbed::require_preload(const std::string& who) const {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  if (umockdev_in_mock_environment()) return {};
  return fail(Errc::device, who +
                                " needs umockdev's preload: run this program as "
                                "'umockdev-wrapper PROGRAM' (or with LD_PRELOAD=libumockdev-preload.so.0)");
}

Status SharedTestbed::add_from_string(const std::string& description) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  std::istringstream lines(description);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("P: ", 0) != 0) continue;
    const std::string syspath = "/sys" + line.substr(3);
    if (fs::exists(s.root + syspath + "/uevent"))
      return fail(Errc::device, "cannot add " + syspath +
                                    " to the umockdev testbed: another emulated device in this process has it");
  }
  GError* error = nullptr;
  if (!umockdev_testbed_add_from_string(s.testbed, description.c_str(), &error)) {
    const std::string message = error != nullptr ? error->message : "unknown error";
    g_clear_error(&error);
    return fail(Errc::device, message);
  }
  return {};
}

void SharedTestbed::remove_device(const std::string& syspath) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  const std::vector<std::string> nodes = nodes_under(s.root + syspath);
  umockdev_testbed_remove_device(s.testbed, syspath.c_str());
  std::error_code ec;
  for (const std::string& node : nodes) {
    fs::remove(s.root + node, ec);
    std::string entry = node.substr(5);  // "/dev/" off; .node names "243:0", not a path
    std::replace(entry.begin(), entry.end(), '/', '_');
    fs::remove(s.root + "/dev/.node/" + entry, ec);
  }
  remove_dangling_links(s.root);
}

Result<int> SharedTestbed::make_fifo_node(const std::string& node) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  const std::string path = s.root + node;
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  ::unlink(path.c_str());
  if (::mkfifo(path.c_str(), 0666) != 0) return fail(Errc::io, "cannot create " + path + ": " + std::strerror(errno));
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fail(Errc::io, "cannot open " + path + ": " + std::strerror(errno));
  return fd;
}

void SharedTestbed::remove_node(const std::string& node) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  ::unlink((s.root + node).c_str());
}

Status SharedTestbed::attach_ioctl(const std::string& node, UMockdevIoctlBase* handler) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  if (s.attached.count(node) != 0)
    return fail(Errc::device, node + " is served already by another emulated device in this process");
  GError* error = nullptr;
  if (!umockdev_testbed_attach_ioctl(s.testbed, node.c_str(), handler, &error)) {
    const std::string message = error != nullptr ? error->message : "unknown error";
    g_clear_error(&error);
    return fail(Errc::device, "umockdev refused an ioctl handler for " + node + ": " + message);
  }
  s.attached.insert(node);
  attached_.push_back(node);
  return {};
}

void SharedTestbed::detach_ioctl(const std::string& node) {
  Shared& s = shared();
  const std::lock_guard lock(s.mutex);
  const auto mine = std::find(attached_.begin(), attached_.end(), node);
  if (mine == attached_.end()) return;
  attached_.erase(mine);
  umockdev_testbed_detach_ioctl(s.testbed, node.c_str(), nullptr);
  s.attached.erase(node);
}

}  // namespace arkiosk::hil
