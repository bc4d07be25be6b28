"""One error shape for every failure: FastAPI's `{"detail": …}`, always with a sentence.

422 keeps FastAPI's list of `{"loc", "msg", "type"}` (loc names the field) and adds `message`,
the first problem as one sentence. Domain checks (plans, vehicles, roads, limits) raise
`unprocessable(field, reason)` so they look the same as pydantic's. A bench that refuses a run
(service/admission.py BusyError) is a 409 with the sentence and its `code` ("busy", "latched",
"alarm", "hold", "calibration_overdue"): a client acts on the code, never on the words.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from trackbench.service.admission import BusyError


class UnprocessableError(Exception):
    """One or more fields refused: [(location, reason), …], the first the sentence's."""

    def __init__(self, problems: list[tuple[list[str | int], str]]) -> None:
        self.problems = problems
        location, reason = problems[0]
        super().__init__(f"{'.'.join(map(str, location))}: {reason}")


def unprocessable(field: str, reason: str, where: str = "body") -> UnprocessableError:
    """A 422 for `field` (a dotted path such as "steps[0].pressure_mpa")."""
    return unprocessable_each([(field, reason)], where)


def unprocessable_each(faults: list[tuple[str, str]], where: str = "body") -> UnprocessableError:
    """A 422 naming several fields at once (a plan's steps, each with its fault)."""
    return UnprocessableError([([where, *field.split(".")], reason) for field, reason in faults])


def _sentence(errors: list[dict[str, Any]]) -> str:
    first = errors[0]
    location = ".".join(str(part) for part in first.get("loc", ()))
    return f"{location}: {first.get('msg', 'invalid')}"


def install(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [
            {"loc": list(e.get("loc", ())), "msg": e.get("msg", ""), "type": e.get("type", "")}
            for e in exc.errors()
        ]
        return JSONResponse(
            status_code=422,
            content=jsonable_encoder({"detail": errors, "message": _sentence(errors)}),
        )

    @app.exception_handler(UnprocessableError)
    async def _domain(_request: Request, exc: UnprocessableError) -> JSONResponse:
        errors = [
            {"loc": location, "msg": reason, "type": "value_error"}
            for location, reason in exc.problems
        ]
        return JSONResponse(status_code=422, content={"detail": errors, "message": str(exc)})

    @app.exception_handler(BusyError)
    async def _refused(_request: Request, exc: BusyError) -> JSONResponse:
        return JSONResponse(status_code=409, content={"detail": str(exc), "code": exc.code})
