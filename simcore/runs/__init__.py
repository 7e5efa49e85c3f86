"""A run: the time loop and what lets it stop and go on.

* :mod:`.runner` - one run from its initial state: the time loop, the
  recording, the checkpoints (:func:`simcore.run` calls it);
* :mod:`.checkpoint` - checkpoints as plain arrays; :mod:`.continuation` -
  continuing a finished run to a later ``t_end``; :mod:`.replay` -
  continuing across builds, after a bit-for-bit replay;
* :mod:`.resources` - the memory a run needs, checked before any work;
* :mod:`.evaluation` - one force evaluation at fixed positions
  (:func:`simcore.evaluate`).

(Not ``simcore.run``: that name is the public function.)
"""
