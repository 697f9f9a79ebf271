# DMPL Studio: the service (FastAPI on uvicorn) serving the browser studio at /.
# SQLite in the /data volume by default; set DATABASE_URL for PostgreSQL.
#
#   docker build -t dmpl-studio .
#   docker run -p 8000:8000 -v dmpl-data:/data dmpl-studio
#
# Stage 1 builds the studio's static files; only they reach the final image.
FROM node:20-slim AS studio
WORKDIR /web
COPY web/package.json web/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY web/ ./
RUN npm run build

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
COPY --from=studio /web/dist ./web

ENV DATABASE_URL=sqlite:////data/dmpl-studio.db \
    DMPL_WEB_DIR=/app/web

RUN useradd --create-home --uid 10001 dmpl && mkdir /data && chown dmpl:dmpl /data
USER dmpl
VOLUME ["/data"]
EXPOSE 8000

# Without DMPL_API_TOKEN a token is generated on first start and printed once (docker logs);
# the studio at http://localhost:8000/ asks for it.
CMD ["python", "-m", "server", "serve", "--host", "0.0.0.0", "--port", "8000", "--examples"]
