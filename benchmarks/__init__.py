"""pyskin's benchmarks: ``python -m benchmarks`` (see ``--help``).

Every figure is printed next to a baseline measured in the same run on the same data, as a
ratio. Targets are checked and printed as PASS or MISS; nothing here fails a build on timing.
"""
