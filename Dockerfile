# DMPL Studio service: FastAPI on uvicorn, SQLite in the /data volume by default.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /app
COPY pyproject.toml README.md ./
COPY dmpl_core ./dmpl_core
COPY server ./server
# The Alembic migrations ship inside the package (server/migrations).
RUN pip install ".[server]"

ENV DATABASE_URL=sqlite:////data/dmpl-studio.db

RUN useradd --create-home --uid 10001 dmpl && mkdir /data && chown dmpl:dmpl /data
USER dmpl
VOLUME ["/data"]
EXPOSE 8000

# Without DMPL_API_TOKEN a token is generated on first start and printed once (docker logs).
CMD ["python", "-m", "server", "serve", "--host", "0.0.0.0", "--port", "8000", "--examples"]
