"""Hardware bridge: the host side of the serial protocol to the STM32 drive board (docs/protocol.md).

``protocol`` encodes and decodes frames, ``safety`` checks a drive before anything is sent,
``transport`` talks to a board over pyserial, ``emulator`` is a software board with the
firmware's state machine, ``mirror`` runs the simulation and the board side by side.
"""
