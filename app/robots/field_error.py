"""A request the engine refuses by field and rule: a typed motion, a task, a gain out of range."""


class FieldError(ValueError):
    """A value that cannot be used; ``field`` names the JSON path, ``rule`` what is wrong with it."""

    def __init__(self, field: str, rule: str):
        self.field, self.rule = field, rule
        super().__init__(f"{field}: {rule}")

    def __reduce__(self):  # crosses a worker process's pipe with its field and rule
        return (type(self), (self.field, self.rule))
