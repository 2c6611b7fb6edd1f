"""The context-translation model (Liu et al. 2018, as the seed paper uses it for ceiling tiles, §3.2-3.3): it
turns a demonstration frame seen in one context (view, scene) into the frame the same moment would show in the
target context, given only the target's first frame. Rooms: ``config`` (the sections and the ``paper`` and
``default`` presets), ``images`` (uint8 frames <-> model tensors), ``model`` (encoder, translator, decoder),
``losses`` (eqs. 5-7), ``pairs`` (which frames train it), ``training`` (the loop and ``translate``),
``checkpoint`` (files)."""
