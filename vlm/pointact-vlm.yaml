# pointact-vlm configuration. server.url and server.model are required; every other key is optional
# (defaults shown). Unknown keys are errors; a bad value stops pointact-vlm at start-up naming the file,
# line and field. Check a config, the API key and the server without running:
#   pointact-vlm --config FILE --check
# vlm/README.md explains how to serve Qwen3-VL-4B-Instruct with vLLM or llama.cpp's server.

server:
  url: http://127.0.0.1:8000/v1/chat/completions  # the OpenAI-compatible chat-completions endpoint (http or https)
  model: Qwen/Qwen3-VL-4B-Instruct  # the model name the server serves (vLLM: --served-model-name; --check lists them)
  api_key_env: ""              # name of an environment variable holding the API key ("" = no key)
  api_key_file: ""             # or a file holding it (first line; relative to this file). Never both, never logged
  connect_timeout_ms: 2000     # TCP/TLS connect timeout of one attempt
  timeout_ms: 30000            # total timeout of one attempt (a 4B VLM on a GPU answers in well under a second)
  max_tokens: 256              # bound on the answer's length (two points need about 60)
  tls_verify: true             # verify the server's certificate (https); off only for a self-signed test server
  ca_file: ""                  # a CA bundle for the server's certificate ("" = the system's)

retry:                         # on connection errors, timeouts, 429 and 5xx; never on other 4xx
  max_attempts: 4              # attempts per grounding, the first included
  initial_backoff_ms: 200      # wait before the 2nd attempt; doubles each time, jittered into [1/2, 1] of it
  max_backoff_ms: 5000

format:
  name: qwen3vl                # qwen3vl ([{"point_2d": [x, y], "label", "role"}], 0..1000; the paper's) |
                               # molmo (<point x="" y="" alt="">, percent; first = target) |
                               # gemini_er ([{"point": [y, x], "label"}], 0..1000; first = target)
  prompt: ""                   # the prompt, with {task} where the instruction goes; "" = the format's default
                               # (qwen3vl: the paper's prompt verbatim, method.md §1)

grounding:
  reground_interval_ms: 2000   # when pointactd's health asks for a grounding again (none, rejected or stale), ask
                               # the VLM at most this often
  slow_ms: 5000                # a grounding slower than this (retries included) sets vlm_health reason "slow"

dds:
  domain: 0                    # the robot's DDS domain (pointactd's dds.domain)
  profile: loopback            # loopback | robot | secure (a robot network: needs security) | default | path to a Cyclone XML file (relative: to this file)
  # security:                  # DDS Security (README "DDS Security"; needed by profile secure)
  #   dir: /etc/pointact/security   # the files of pointact-security init (relative: to this file)
  #   role: vlm-bridge             # this participant's identity and permissions

health:
  rate_hz: 2                   # rt/pointact/vlm_health publications per second
