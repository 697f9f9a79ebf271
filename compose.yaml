# DMPL Studio on PostgreSQL: two replicas of the service behind one port.
#
#   DMPL_API_TOKEN=$(openssl rand -hex 24) docker compose up -d --build
#   open http://localhost:8000/#token=<the token>
#
# Any replica can serve any session: inputs, barge-in and the live stream are coordinated
# through PostgreSQL (docs/server.md, "Several processes"), so the proxy needs no stickiness.
# More replicas: `docker compose up -d --scale dmpl=4` (then `docker compose restart proxy`,
# which resolves the replicas when it starts).

services:
  db:
    image: postgres:16-alpine
    environment:
      POSTGRES_USER: dmpl
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-dmpl}
      POSTGRES_DB: dmpl
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U dmpl -d dmpl"]
      interval: 5s
      timeout: 5s
      retries: 20

  dmpl:
    build: .
    image: dmpl-studio
    environment:
      DATABASE_URL: postgresql://dmpl:${POSTGRES_PASSWORD:-dmpl}@db:5432/dmpl
      # One token for every replica (a generated one would be printed by whichever started first).
      DMPL_API_TOKEN: ${DMPL_API_TOKEN:?set DMPL_API_TOKEN, e.g. DMPL_API_TOKEN=$(openssl rand -hex 24)}
      # Sites allowed to embed the chat widget, e.g. '["https://www.example.com"]'.
      DMPL_CORS_ORIGINS: ${DMPL_CORS_ORIGINS:-[]}
    depends_on:
      db:
        condition: service_healthy
    deploy:
      replicas: 2
    # The replicas migrate under an advisory lock, so starting together is safe.

  proxy:
    image: nginx:1.27-alpine
    ports:
      - "${DMPL_PORT:-8000}:80"
    depends_on:
      dmpl:
        condition: service_healthy
    configs:
      - source: nginx
        target: /etc/nginx/conf.d/default.conf

configs:
  nginx:
    content: |
      # Round robin over every address "dmpl" resolves to (one per replica).
      upstream replicas { server dmpl:8000; }
      server {
        listen 80;
        client_max_body_size 4m;
        location / {
          proxy_pass http://replicas;
          proxy_http_version 1.1;
          proxy_set_header Host $$host;
          proxy_set_header X-Forwarded-For $$proxy_add_x_forwarded_for;
          proxy_set_header Connection "";
          # Server-sent events: pass every entry on at once, and keep quiet streams open
          # (the service sends a keep-alive every 15 s).
          proxy_buffering off;
          proxy_read_timeout 1h;
        }
      }

volumes:
  pgdata:
