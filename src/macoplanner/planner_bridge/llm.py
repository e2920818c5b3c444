"""An OpenAI-compatible chat-completions endpoint, through the `openai` Python client.

Settings come from flags, else the environment (`MACOPLANNER_LLM_BASE_URL`,
`MACOPLANNER_LLM_MODEL`, `MACOPLANNER_LLM_API_KEY`, then `OPENAI_API_KEY`). Every call sends
a fresh message list — no conversation state is kept between calls, so tasks cannot leak into
each other (the paper's request isolation) — at temperature 0, with a bounded answer length,
a timeout and no automatic retries (a failed call is a failed candidate, never a hang).
Each exchange is recorded so that reports can show what the model was asked and answered.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from macoplanner.grammar.diagnostics import UnusableInput

ENV_BASE_URL = "MACOPLANNER_LLM_BASE_URL"
ENV_MODEL = "MACOPLANNER_LLM_MODEL"
ENV_API_KEY = "MACOPLANNER_LLM_API_KEY"
NO_KEY = "not-needed"  # local servers ignore the key; the client insists on one


class LLMConfigError(UnusableInput, ValueError):
    """Missing or unusable endpoint settings (a usage error)."""


@dataclass(frozen=True)
class LLMSettings:
    base_url: str | None
    model: str
    api_key: str
    temperature: float = 0.0
    max_tokens: int = 1024
    timeout_s: float = 120.0
    seed: int | None = 0

    @classmethod
    def resolve(cls, base_url: str | None = None, model: str | None = None,
                api_key: str | None = None, env: Mapping[str, str] | None = None,
                **kw: object) -> LLMSettings:
        """Flags first, then the environment; a model name is required."""
        env = os.environ if env is None else env
        url = base_url or env.get(ENV_BASE_URL) or None
        name = model or env.get(ENV_MODEL)
        if not name:
            raise LLMConfigError(f"no model: give --llm-model or set {ENV_MODEL}")
        key = api_key or env.get(ENV_API_KEY) or env.get("OPENAI_API_KEY") or NO_KEY
        return cls(url, name, key, **kw)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Exchange:
    """One request and its answer (or the error that replaced it)."""

    messages: tuple[Mapping[str, str], ...]
    answer: str | None
    error: str | None = None


@dataclass
class ChatClient:
    """`chat(messages) -> str` over one endpoint; keeps the transcript of this run."""

    settings: LLMSettings
    transcript: list[Exchange] = field(default_factory=list)

    def __post_init__(self) -> None:
        import openai

        self._client = openai.OpenAI(base_url=self.settings.base_url,
                                     api_key=self.settings.api_key,
                                     timeout=self.settings.timeout_s, max_retries=0)

    def __call__(self, messages: Sequence[Mapping[str, str]]) -> str:
        msgs = tuple(dict(m) for m in messages)
        try:
            kw: dict[str, object] = {}
            if self.settings.seed is not None:
                kw["seed"] = self.settings.seed
            resp = self._client.chat.completions.create(
                model=self.settings.model, messages=list(msgs),  # type: ignore[arg-type]
                temperature=self.settings.temperature, max_tokens=self.settings.max_tokens,
                **kw)  # type: ignore[call-overload]
            choices = getattr(resp, "choices", None) or []
            content = choices[0].message.content if choices else None
            if not isinstance(content, str):
                raise RuntimeError("the endpoint returned no message content")
        except Exception as e:
            self.transcript.append(Exchange(msgs, None, f"{type(e).__name__}: {e}"))
            raise
        self.transcript.append(Exchange(msgs, content))
        return content
