"""Compiled code from the project's own Python sources (numba optional).

* :mod:`.specializer`  one-state methods and generated source rewritten for numba
* :mod:`.module_cache` the rewritten modules loaded, their machine code cached on disk
"""
