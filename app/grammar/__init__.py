"""The answer notation's grammar, a leaf every layer may read: nothing here imports the rest of app.

- parser.py: the whitelist parser (never eval/exec/sympify/parse_expr of user text);
- dimensions.py: SI units of the exam's symbols and the unit grammar a robot's parameters use.

The engine reads it for a description's formulas, the checker for a student's answer.
"""
