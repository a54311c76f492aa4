"""From a capture to a volume: the options, the set-up (what a reconstruction models),
the result, and ``reconstruct()``.
"""
