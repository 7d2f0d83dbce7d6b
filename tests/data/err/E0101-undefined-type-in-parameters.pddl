(define (domain lights)
  (:requirements :typing)
  (:types light)
  (:predicates (on ?l - light))
  (:action switch
    :parameters (?l - lamp)
    :precondition (not (on ?l))
    :effect (on ?l)))
