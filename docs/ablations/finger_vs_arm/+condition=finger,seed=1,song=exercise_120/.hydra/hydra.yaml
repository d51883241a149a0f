hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: /work/exp/s20/fva/finger_vs_arm
    subdir: ${hydra.job.override_dirname}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 1
    backend: null
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      song: exercise_60,exercise_120,exercise_180,exercise_240
      +condition: finger,arm,finger_no_curriculum
      seed: 0,1
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath:
  - file:///work/exp/s20/sweepclone/conf
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.searchpath=[file:///work/exp/s20/sweepclone/conf]
    - hydra.sweep.dir=/work/exp/s20/fva/finger_vs_arm
    - hydra.sweep.subdir=${hydra.job.override_dirname}
    - hydra.job.chdir=false
    - hydra.job.config.override_dirname.exclude_keys=[out,progress,hydra.launcher.n_jobs,scale/finger_vs_arm]
    - hydra/launcher=joblib
    - hydra.launcher.n_jobs=1
    - hydra.mode=MULTIRUN
    task:
    - song=exercise_120
    - +condition=finger
    - seed=1
    - scale/finger_vs_arm=cpu
  job:
    name: sweep
    chdir: false
    override_dirname: +condition=finger,seed=1,song=exercise_120
    id: sweep_7
    num: 7
    config_name: finger_vs_arm
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - out
        - progress
        - hydra.launcher.n_jobs
        - scale/finger_vs_arm
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/exp/s20
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: dexdrummer
      schema: pkg
      provider: main
    - path: /work/exp/s20/sweepclone/sweeps
      schema: file
      provider: command-line
    - path: /work/exp/s20/sweepclone/conf
      schema: file
      provider: hydra.searchpath in command-line
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/exp/s20/fva/finger_vs_arm/+condition=finger,seed=1,song=exercise_120
    choices:
      scale/finger_vs_arm: cpu
      preset: cpu
      agent: ppo
      randomization: paper
      reward: paper
      planner: default
      task: unimanual_exercise
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: joblib
      hydra/output: default
  verbose: false
