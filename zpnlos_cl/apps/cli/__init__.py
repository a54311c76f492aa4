"""The ``zpnlos`` command: demo, devices, synth, reconstruct, plan, info, batch, compare, show,
bench.

A user mistake (bad file, bad option, missing folder, no device) prints one line on stderr that
names the problem and the fix and exits with status 2, leaving no output file. Ctrl-C stops
cleanly (status 130) without half-written files. Anything else is a bug: it shows its traceback
and asks for a report.

One module per command (``demo``, ``devices``, ``synth``, ``reconstruct``, ``plan``, ``info``,
``batch``, ``compare``, ``show``, ``bench``); ``main`` builds the parser and runs one;
``process`` starts and ends the process around it (the console script).
"""
