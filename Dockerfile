# Surveyless in a container. Data (SQLite database, generated secret key) lives in /app/var;
# mount a volume there, or point SURVEYLESS_DATABASE_URL at PostgreSQL.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    SURVEYLESS_VAR_DIR=/app/var \
    SURVEYLESS_DATABASE_URL=sqlite:////app/var/surveyless.db

WORKDIR /app
RUN groupadd --system surveyless && useradd --system --gid surveyless --home /app surveyless
COPY requirements-app.lock ./
RUN pip install -r requirements-app.lock
COPY pyproject.toml README.md alembic.ini ./
COPY app ./app
COPY migrations ./migrations
COPY templates ./templates
COPY static ./static
RUN pip install --no-deps -e . && mkdir -p /app/var && chown -R surveyless:surveyless /app/var

USER surveyless
VOLUME ["/app/var"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD python -c "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=4).status == 200 else 1)"
CMD ["surveyless", "serve", "--host", "0.0.0.0", "--port", "8000"]
