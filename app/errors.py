"""Errors the solvers raise; adapters turn them into HTTP 422 or a message in a panel."""


class ParameterError(ValueError):
    """A parameter is outside its valid range; names the field and the rule."""

    def __init__(self, field: str, rule: str, value: object = None):
        self.field = field
        self.rule = rule
        self.value = value
        super().__init__(f"{field}: must be {rule} (got {value!r})")

    def __reduce__(self):
        # Crosses from a worker process to the server (app.workers) with its fields intact.
        return (type(self), (self.field, self.rule, self.value))


class NoSolutionError(ValueError):
    """The configuration has no answer (singular Jacobian, M not positive definite, ...)."""


class RequestError(Exception):
    """A solver's refusal, located at the request field it comes from."""

    def __init__(self, loc: tuple[str, ...], msg: str, kind: str, value: object = None):
        super().__init__(msg)
        self.loc, self.msg, self.kind, self.value = loc, msg, kind, value
