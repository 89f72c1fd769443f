"""The pure core: numpy values in, values out (no files, sockets, clocks, threads or env).

``tests/test_layering.py`` enforces it and lists what still needs refactoring.
"""
