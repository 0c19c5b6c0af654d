"""What several adapters need behind their routes: robots read from user text in a worker process
(descriptions.py), their models derived fairly in worker lanes (models.py), who may drive a
classroom or see a variant's answers (access.py), where a robot's lab lives (lab_address.py) and the
lab's page with the version the exam page embeds it at (lab_page.py).

Below the adapters (the JSON API, the lab, the pages), above the engine and the exercise types; the
adapters share these instead of importing each other.
"""
