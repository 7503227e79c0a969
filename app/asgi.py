"""The ASGI entry point for uvicorn: ``uvicorn app.asgi:app``.

Once the app is built, everything it holds (modules, routes, templates, the physics' tables) is
moved out of the garbage collector's reach (:func:`gc.freeze`): they live as long as the
process, and a full collection no longer walks them. Measured under 32 connections on a bench
read, the longest collection pause fell from about 150 ms to 10 ms and the time spent
collecting from 9 % to 3 % (a server process only: tests build and drop many apps, which
frozen would never be collected).
"""

import gc

from app.main import create_app

app = create_app()
gc.collect()
gc.freeze()
