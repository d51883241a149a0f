# The default mapping of MIDI drum notes onto the seven pieces (shared/reference/midi_drums.md).
# Copy this file, edit it, and pass it as `--mapping my_kit.yaml` (or `mapping=...` to a job).
# Notes in neither table are dropped and counted as `unmapped`.
pieces:
  snare: [37, 38, 39, 40]
  tom_high: [48, 50]
  tom_mid: [45, 47]
  tom_floor: [41, 43, 58]
  hihat: [22, 26, 42, 46]
  crash: [49, 52, 55, 57]
  ride: [51, 53, 59]
dropped:
  kick: [35, 36]
  hihat_pedal: [44]
