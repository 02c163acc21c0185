# Shared by fig_5_1.sh and fig_5_2.sh: the appliance plays SCENE with its keyed output
# (alpha), and the snapshot FIGURE's alpha (where a virtual object shows) is checked
# against truth.py's cast of the scene from the camera the trajectory holds still: the
# virtual surface nearer than the real one. Source it after scenario.sh.
# usage: check_occlusion ARKIOSK SCENE FIGURE TRAJECTORY DIR
check_occlusion() {
  local here scenes
  here=$(dirname "${BASH_SOURCE[0]}")
  scenes="$here/../scenes"
  play_scene "$1" "$2" "$5" --output alpha
  json_true "$out" "'$3' in j['figures']" "the appliance took $3"
  truth occlusion "$scenes/$2.json" "$5/$3.png" "$here/../trajectories/$4" >"$5/check.json"
  cat "$5/check.json"
  json_true "$5/check.json" "j['truth_hidden_px'] > 5000" "the truth has virtual surface hidden by real surface (the figure shows occlusion)"
  json_true "$5/check.json" "j['iou'] > 0.998" "the visible virtual pixels match the truth (IoU > 0.998)"
  json_true "$5/check.json" "j['wrong_outside_band_px'] <= 20" \
    "at most 20 pixels disagree with the truth beyond its edge band (the edge pixels grown by 2 px)"
  json_true "$5/check.json" "j['shown_where_hidden_px'] <= 10" "no virtual surface shows where a real one hides it"
}
