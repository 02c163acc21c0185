#pragma once
// The one umockdev testbed of this process, shared by the emulated devices in it.
//
// umockdev_testbed_new() points the process-wide $UMOCKDEV_DIR at a new root of its own,
// and freeing a testbed unsets it, so two testbeds in one process undo each other: the
// emulated tracker and the emulated GPIO chip could not run side by side. Each emulator
// holds a SharedTestbed instead. The first one made creates the testbed, later ones
// join it, and the last one destroyed frees it (with its root directory). Every umockdev
// call on the testbed goes through here, under one lock: umockdev's testbed object is
// not thread-safe, and the emulators call it from threads of their own (a replug on the
// test's thread, an ioctl handler attached on an emulator's glib thread).
//
// Each emulator owns its own devices and nodes in the testbed and removes them when it
// stops, so that the others keep theirs and it may start again beside them.
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"

// umockdev's handler type, declared as umockdev.h declares it, so that this header needs
// no glib.
typedef struct _UMockdevIoctlBase UMockdevIoctlBase;

namespace arkiosk::hil {

class SharedTestbed {
 public:
  SharedTestbed();   // creates the process's testbed, or joins it
  ~SharedTestbed();  // leaves it (detaching what this handle attached); the last frees it
  SharedTestbed(const SharedTestbed&) = delete;
  SharedTestbed& operator=(const SharedTestbed&) = delete;

  // The testbed's root ($UMOCKDEV_DIR): its sys/ and dev/ are under it.
  std::string root_dir() const;

  // Fails, saying how to run the program, unless it runs under umockdev's preload. `who`
  // ("the emulated tracker") begins the message. umockdev caches the first answer, which
  // is only right once a testbed exists: ask here, not before.
  Status require_preload(const std::string& who) const;

  // Adds devices from umockdev-record text ("P: /devices/...\nE: ..."). A device that is
  // already there (another emulator in this process has it) fails here: umockdev would
  // abort the process.
  Status add_from_string(const std::string& description);
  // Removes a device and its children with their /dev nodes and /dev/.node entries, and
  // the /sys/bus, /sys/class and /sys/dev links that umockdev leaves pointing nowhere
  // (adding the device again would fail on them). Other devices keep theirs.
  void remove_device(const std::string& syspath);

  // Creates `node` ("/dev/hidraw0") under the root as a FIFO and returns this process's
  // end of it, open read-write and non-blocking. A FIFO because poll() is not
  // intercepted: the emulator keeps one byte in it per report or event queued, so a
  // client's poll() tells the truth.
  Result<int> make_fifo_node(const std::string& node);
  void remove_node(const std::string& node);

  // Serves `node`'s ioctls and reads with `handler`, in the glib main context that is the
  // calling thread's default. Fails when an emulator in this process serves it already.
  Status attach_ioctl(const std::string& node, UMockdevIoctlBase* handler);
  // Detaches a node this handle attached (others' nodes are left alone).
  void detach_ioctl(const std::string& node);

 private:
  std::vector<std::string> attached_;  // nodes this handle attached
};

}  // namespace arkiosk::hil
