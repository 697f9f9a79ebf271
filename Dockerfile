# DMPL Studio: the service (FastAPI on uvicorn) serving the browser studio at / and the chat
# widget at /widget.js. The image installs the same wheel `python -m build` makes from the
# repository, so what runs here is what `pip install` gives.
#
#   docker build -t dmpl-studio .
#   docker run -p 8000:8000 -v dmpl-data:/data dmpl-studio
#
# SQLite in the /data volume by default; set DATABASE_URL for PostgreSQL (compose.yaml runs two
# replicas on PostgreSQL behind one port).

# 1. The studio and the widget (web/dist).
FROM node:20-slim AS studio
WORKDIR /src/web
COPY web/package.json web/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY web/ ./
RUN npm run build

# 2. The wheel. web/dist comes from stage 1, newer than the sources, so the build hook takes it
#    as it is (this stage has no npm: a stale build would stop here, saying so).
FROM python:3.11-slim AS wheel
WORKDIR /src
RUN pip install --no-cache-dir --disable-pip-version-check "build>=1.2,<2" "hatchling>=1.26,<2"
COPY pyproject.toml README.md hatch_build.py ./
COPY dmpl_core ./dmpl_core
COPY server ./server
COPY migrations ./migrations
COPY web ./web
COPY --from=studio /src/web/dist ./web/dist
RUN python -m build --wheel --no-isolation --outdir /dist

# 3. The runtime: slim Python, the wheel and nothing else, as a non-root user.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

COPY --from=wheel /dist/ /tmp/dist/
RUN pip install /tmp/dist/*.whl && rm -rf /tmp/dist \
    && useradd --create-home --uid 10001 dmpl && mkdir /data && chown dmpl:dmpl /data

ENV DATABASE_URL=sqlite:////data/dmpl-studio.db
USER dmpl
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8000

# /healthz answers 200 while the database answers (503 when it does not).
HEALTHCHECK --interval=15s --timeout=5s --start-period=60s --retries=3 \
  CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status != 200)"]

# Without DMPL_API_TOKEN a token is generated on first start and printed once (docker logs);
# the studio at http://localhost:8000/ asks for it.
CMD ["dmpl", "serve", "--host", "0.0.0.0", "--port", "8000", "--examples"]
