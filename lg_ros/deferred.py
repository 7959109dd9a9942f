"""`Deferred`: a result finished on first demand, the handle of work already under way.

An asynchronous evaluation sends its requests at once and hands back a Deferred; the
caller goes on with its own work, and `result()` then waits for the answers.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar('T')
U = TypeVar('U')


class Deferred(Generic[T]):

    def __init__(self, finish: Callable[[], T]) -> None:
        """`finish()` completes the work and returns its result; it runs once."""
        self._finish: Callable[[], T] | None = finish
        self._value: T | None = None
        self._error: BaseException | None = None

    def result(self) -> T:
        """The result, finishing the work on the first call (its exception, on every call)."""
        if self._finish is not None:
            finish, self._finish = self._finish, None
            try:
                self._value = finish()
            except BaseException as exc:
                self._error = exc
                raise
        if self._error is not None:
            raise self._error
        return self._value

    def then(self, convert: Callable[[T], U]) -> 'Deferred[U]':
        """A Deferred of `convert(result)`."""
        return Deferred(lambda: convert(self.result()))
