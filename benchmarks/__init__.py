"""The benchmark of the compiled pipeline against a naive one (``python -m benchmarks.bench``,
``make bench``). It needs the derivation (``derive/``, SymPy), so it lives beside it, outside
the installed package."""
