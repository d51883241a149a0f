"""A performance and what it leaves behind, for every job that performs: ``play``, ``eval``,
training's evaluations and ``deploy``.

``record``: one episode stepped and recorded (``perform``) and scored (``performance_metrics``);
``video``: frames rendered from the physics at the video's own rate, tiled and encoded while the
episode runs; ``audio``: the played hits (and the score) rendered to sound with FluidSynth;
``interrupt``: SIGINT and SIGTERM mid-job, which leave a run marked ``PARTIAL``;
``outputs``: the run directory's files (``metrics.json``, ``played.mid``, ``timeline.png``, ``drift.png``,
``played.wav``, ``video.mp4``).
"""

from dexdrummer.performance.outputs import (MediaSettings, media_settings, run_dir, run_path, write_partial,
                                            write_performance)
from dexdrummer.performance.record import perform, performance_metrics

__all__ = ["MediaSettings", "media_settings", "perform", "performance_metrics", "run_dir", "run_path",
           "write_partial", "write_performance"]
