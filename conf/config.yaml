# DexDrummer's root config. Every job composes it; override any key on the command line:
#   dexdrummer env-info task=unimanual_exercise task.lookahead=10
#   dexdrummer play song=funk_hard tempo_scale=2 video=false out=runs/funk
#   dexdrummer play video.cameras=drummer,front audio.reference=true
defaults:
  - task: bimanual_song   # the stage: conf/task/{bimanual_song,unimanual_exercise,unimanual_two_drum}.yaml
  - planner: default     # primitives and arm optimiser: conf/planner/default.yaml
  - reward: paper         # the reward terms: conf/reward/{paper,arm_driven}.yaml
  - randomization: none   # domain randomisation: conf/randomization/{none,paper}.yaml
  - agent: ppo            # training: conf/agent/ppo.yaml
  - _self_
  - optional preset: null # a training scale: conf/preset/{smoke,cpu,paper}.yaml

# Shortcuts into the task: null keeps the task's own value.
song: null             # a built-in name (`dexdrummer songs`) or a path to a MIDI file
tempo_scale: null      # slow the song down this many times (the paper uses 3 for songs)
repeat: null           # play the song this many times over, whole bars apart, before the segment is cut (song.repeat=N too)
hands: null            # 1 or 2
segment:
  start_s: null        # performance seconds, after the tempo factor
  duration_s: null
mapping: null          # note mapping: default, two_drum, or a .yaml/.json file (see conf/mappings/)
video:                 # a performance's video.mp4 (play, eval, training's last evaluation); video=false: none
  enabled: true
  cameras: [drummer]   # tiled views: drummer, front, overhead, side, behind, hand_right, hand_left
  fps: 60              # frames rendered from the physics at this rate, not only at the 20 Hz control steps
  width: 640           # of each view (at most 1280 x 960)
  height: 480
  quality: fast        # fast: no shadows, reflections or antialiasing; full: all three, about 3x the render time
audio:                 # played.wav from the played hits (FluidSynth), the sound of video.mp4; audio=false: none
  enabled: true
  reference: false     # true: the score's own sound on the right channel, the played hits on the left
  soundfont: null      # a General MIDI .sf2; null: the system's (Debian's timgm6mb-soundfont)
progress: true         # a progress bar while a job runs
grasp: null            # reactive (the policy drives the fingers) or fixed (the settled grasp held)
control: null          # training: residual, scratch or planner_only (agent.control)
drive: null            # training: finger or arm (agent.drive)
logger: csv            # training: csv, wandb (offline unless WANDB_MODE says otherwise) or tensorboard
experiment: null       # training: the wandb group; null: the task name (a sweep: the sweep's name)
wandb: {}              # training, logger=wandb: more wandb.init arguments (a sweep sets tags and id)
ablation: null         # a sweep's run: which of the paper's ablations it belongs to (the report's figures)
resume: null           # training: a run directory (or checkpoint) to continue
checkpoint: null       # `dexdrummer eval`: the checkpoint (or run directory) to evaluate
seed: 0
out: null              # run directory; null: runs/<job>/<timestamp>
