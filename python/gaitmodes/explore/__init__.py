"""``gaitmodes explore``: a live explorer in the browser, driven by the native engine.

The run (:mod:`.session`) needs only gaitmodes; the server (:mod:`.server`)
needs the ``explore`` extra (Starlette and uvicorn).
"""
