"""What a run is judged by and shown as: the metrics (:mod:`.metrics`), the summary table at the end of a command
(:mod:`.summary`), the figures like the paper's (:mod:`.plots`) and a results folder's ``index.html``
(:mod:`.index_page`)."""
