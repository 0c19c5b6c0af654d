"""What several adapters need of the engine, behind their routes: robots read from user text in a
worker process (descriptions.py) and their models derived fairly in worker lanes (models.py).

Below the adapters (the JSON API, the lab, the pages), above the engine and the exercise types; the
adapters share these instead of importing each other.
"""
