# The configuration of an `arkiosk run` under arkiosk-emulate in a shell test: its state
# in STATE_DIR, the emulated camera at 1280x720, the headless display writing every frame
# to FRAMES_DIR/f-NNNNN.png (the frame number the log's "(frame N)" gives), a status line
# every second, and the world SCENE (default table).
# usage: write_headless_run_config FILE STATE_DIR FRAMES_DIR [SCENE]
write_headless_run_config() {
  cat >"$1" <<TOML
[state]
dir = "$2"
[camera]
source = "emulated"
width = 1280
height = 720
[display]
backend = "headless"
frames = "$3/f-%05d.png"
[appliance]
status_interval_s = 1.0
[world]
scene = "${4:-table}"
TOML
}
