# TrackBench: the service, or the bench twin (same image, another command).
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md ./
COPY backend backend
COPY migrations migrations
COPY frontend frontend
# editable: the service finds migrations/ and frontend/ beside the package, as in the repository
RUN pip install --no-cache-dir -e '.[postgres]'
ENV TRACKBENCH_DATA_DIR=/data
VOLUME /data
EXPOSE 8000
CMD ["trackbench", "serve"]
