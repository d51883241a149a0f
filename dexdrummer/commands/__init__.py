"""The ``dexdrummer`` subcommands, by kind (``dexdrummer/cli.py`` holds the parser):

- ``music``: songs, song-info, score-hits, export (the music layer only: a fast start);
- ``jobs``: config, play, train, eval, deploy, export-policy, sweep, report, play-all, bench;
- ``stage``: env-info, render-scene, grasp-check, grasp-synth.

Each ``cmd_NAME(args)`` takes the parsed arguments and returns the exit status.
"""
